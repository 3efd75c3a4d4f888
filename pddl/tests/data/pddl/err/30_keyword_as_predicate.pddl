; expect: 7:32 expected a predicate name, found keyword `or`
(define (domain blocks)
  (:requirements :strips)
  (:predicates (on ?x ?y) (clear ?x) (handempty) (holding ?x))
  (:action pick :parameters (?x)
    :precondition (clear ?x)
    :effect (and (holding ?x) (or (clear ?x) (handempty)))))
