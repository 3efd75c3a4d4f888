; expect: 8:35 predicate `on` takes 2 arguments, but 1 is given
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (clear ?x) (handempty) (holding ?x))
  (:action unstack
    :parameters (?x ?y)
    :precondition (and (on ?x ?y) (clear ?x))
    :effect (and (clear ?y) (not (on ?x)))))
