; expect: 7:25 undeclared predicate `onn`
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (clear ?x) (handempty) (holding ?x))
  (:action unstack
    :parameters (?x ?y)
    :precondition (and (onn ?x ?y) (clear ?x))
    :effect (and (clear ?y) (not (on ?x ?y)))))
