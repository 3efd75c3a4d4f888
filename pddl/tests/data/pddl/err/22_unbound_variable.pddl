; expect: 7:42 unbound variable `?z`
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (clear ?x) (handempty) (holding ?x))
  (:action unstack
    :parameters (?x ?y)
    :precondition (and (on ?x ?y) (clear ?z))
    :effect (and (clear ?y) (not (on ?x ?y)))))
